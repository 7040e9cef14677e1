# The navigation loop without the stall check (progress_timeout 0), the default before the
# progress check was turned on: `navlearn evaluate local ... --config benchmarks/configs/progress_check_off.yaml`
# reproduces the closed-loop results measured before then (README, "The progress check").
navigation:
  progress_timeout: 0.0
