"""Parameter studies: specifications, Dask execution, results store, figures and report."""
