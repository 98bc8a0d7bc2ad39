"""Eddy (1977) itself: the numbers it prints, its Tables 5.1/5.2 checked, and the Chapter V study."""
