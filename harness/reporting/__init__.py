"""results/ from run folders: the summary and RESULTS.md (report), the figures (figures, overlays).
Reads run folders only, through harness.runfolder; imports no torch, SB3 or custom_policies.
"""
