// The browser spectator (see docs/spectator.md); filled in next.
