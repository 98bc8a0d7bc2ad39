"""Chapter III–IV ligament tests: the simulated tensile test, its records, the MuJoCo test machine, fitting A1..A5."""
