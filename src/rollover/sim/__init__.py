"""The model registry, the cached runners, the simulator, the predictor and the independent
CommonRoad truth."""
