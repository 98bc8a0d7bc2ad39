"""Builders of shipped data: run by a developer to regenerate files the package ships, never at run time."""
