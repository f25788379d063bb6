"""The bottom floor: the bad-input error, the command-line layer, YAML reading and writing, and the
statistics. Imports nothing else of the harness.
"""
