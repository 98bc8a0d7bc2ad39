"""The reference's room ``chain``: chains of vertebrae (docs/CHAIN.md): the description, stacked chains, loads, the
prepared arrays, the system, its quasi-static history and its dynamic reference."""
