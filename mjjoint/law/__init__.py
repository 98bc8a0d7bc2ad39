"""The tissue law of Eddy (1977), Eq 2.1 (MODEL.md §5), and the paper's constants (Tables 4.1, 4.2)."""
