"""The packaged experiment configurations (``abm.configs``): data files only."""
