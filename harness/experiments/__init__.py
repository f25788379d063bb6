"""The experiments: one YAML file each in this folder (data, not code)."""
