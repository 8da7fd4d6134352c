"""The reacting CFD-DEM bed: reactive parcels, a reacting ideal gas and the slag melt, with their ledgers."""
