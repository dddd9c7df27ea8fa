"""Built-in robot and rig files (YAML), loaded by name through :mod:`wirecal.io`."""
