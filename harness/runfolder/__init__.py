"""A run folder on disk: its status and the one finished rule (status), its files read back as plain
data (data), and the runs table (table). No torch, no SB3: the report and the runs table read runs
through this.
"""
