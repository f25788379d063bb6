"""Many runs: worker processes (pool), the progress bar (progress), the Ray backend, which receives the
function it runs (cluster), and the reproduce matrix (reproduce).
"""
