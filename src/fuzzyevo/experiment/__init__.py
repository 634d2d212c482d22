"""Evolution runs, cross-validation, experiment grids, the results store and executors."""
