"""Optuna studies: study files and their search space (study), the trial objective (objective),
storages (storage), pruning (pruning), a study's outputs (outputs), the validation stage
(validation) and the study run itself (tune).
"""
