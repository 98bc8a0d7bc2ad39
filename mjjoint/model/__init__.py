"""The joint as data: its description (MODEL.md §11), geometry and facet curves, mass properties, loads."""
