"""The reference's room ``formats``: reading a description's fields (``fields``), the joint JSON, the loads CSV and the
result CSV (``io``), the T1 pulse file ``eddy-pulse/1`` (``pulse``, shared with the engine side, §2a)."""
