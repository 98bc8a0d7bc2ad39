"""The MuJoCo scene of a joint or a chain: built with MjSpec, its parameters, facets, options, export, edits."""
