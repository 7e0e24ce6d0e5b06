"""Vehicle models: each module names its state slots once and exposes rhs and outputs."""
