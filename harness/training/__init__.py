"""One run: names to SB3 classes (build), logging and stop rules as SB3 callbacks (callbacks, budget),
training into a run folder (train), the test (evaluate) and loading model.zip without pickled code
(safe_load).
"""
