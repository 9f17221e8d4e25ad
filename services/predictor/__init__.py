"""predictor service: routine prediction per household tick (see README.md)."""
