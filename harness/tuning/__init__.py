"""Optuna studies: study files and the trial objective (study), storages (storage), pruning (pruning),
a study's outputs (outputs), the validation stage (validation) and the study run itself (tune).
"""
