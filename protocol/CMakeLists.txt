# The wire protocol library (issue "Protocol and networking") lands here with protocol/SPEC.md.
