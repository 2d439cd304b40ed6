"""Every figure the project measures, one module per area (``herd bench``)."""
