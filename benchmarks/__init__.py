"""Speed and fidelity benchmarks of roadevo: ``python -m benchmarks`` runs the whole suite."""
