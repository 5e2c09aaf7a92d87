"""The packaged SQL queries and schema (``abm.sql``): data files only."""
