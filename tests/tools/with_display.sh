#!/usr/bin/env bash
# Runs a command with an X display (VTK 9.1 on Debian renders through GLX, even offscreen):
# the current display when DISPLAY is set, else a private Xvfb through xvfb-run.
# Used as the test launcher of test_viz (CROSSCOMPILING_EMULATOR in tests/CMakeLists.txt).
if [ -n "${DISPLAY:-}" ]; then
  exec "$@"
fi
if ! command -v xvfb-run > /dev/null 2>&1; then
  echo "with_display.sh: DISPLAY is not set and xvfb-run is missing (scripts/install_deps.sh installs xvfb xauth)" >&2
  exit 1
fi
# -noreset: the server must not reset when a client disconnects (VTK aborts on a refused
# connection, and a reset refuses connections for a moment)
exec xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" "$@"
