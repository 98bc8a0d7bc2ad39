"""What leaves the program: files written completely or not at all, progress bars, figures, scene pictures."""
