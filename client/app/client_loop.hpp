#pragma once
// The three ways throng-client runs, each to the end of its run: a saved snapshot rendered
// once (no network), a live session headless (EGL, fixed frame rate, PNG/video/snapshot
// outputs) and a live session in a window (GLFW, vsync, mouse and keyboard). Each throws
// AppError with the exit code for what went wrong (errors.hpp).

#include "options.hpp"

namespace throng::client_app {

void render_snapshot(const Options& options);  // --snapshot FILE (--headless --png OUT | window)
void run_headless(const Options& options);     // --server HOST:PORT --headless
void run_window(const Options& options);       // --server HOST:PORT [--window]

// SIGINT/SIGTERM end a run early (outputs are still written).
void install_stop_signals();
[[nodiscard]] bool stop_requested();

}  // namespace throng::client_app
