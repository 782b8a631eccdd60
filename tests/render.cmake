# Tests and benchmark of the renderer (client/render).
