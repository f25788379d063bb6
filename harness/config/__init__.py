"""What an experiment is: the method catalogue (methods), the YAML schema (schema) and the typed,
resolved Experiment (experiment). Imports core and custom_policies only.
"""
