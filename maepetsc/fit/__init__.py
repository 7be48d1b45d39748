"""Parameter fitting: measurements, shape smoothing, forward model, least squares, laws, synthetic data."""
