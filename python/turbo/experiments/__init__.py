"""The seed's experiments: versioned configs, training and evaluation runs, sweeps, reports."""
