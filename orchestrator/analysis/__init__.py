"""Analysis of runs: KPIs, dimensionless groups, the chapter-3 E-S analysis, plots."""
