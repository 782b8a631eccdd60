# throng-client: the render client (spectators, players, headless recordings).
