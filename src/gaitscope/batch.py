"""Run a pipeline over a cohort of trials on Dask (LocalCluster by default, any scheduler)."""
