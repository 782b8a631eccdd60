// Throng protocol decoder (see protocol/SPEC.md); filled in next.
