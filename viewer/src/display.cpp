// Kept apart: Xlib's macros (Success, None, Status) clash with Eigen and VTK.
#include <X11/Xlib.h>

#include <cstdlib>
#include <string>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

void requireDisplay() {
  const char* d = std::getenv("DISPLAY");
  const std::string advice =
      "; the viewer needs an X display: run it under a virtual one, e.g. "
      "`xvfb-run -a vsgrasp-viewer PATH --screenshot view.png`";
  if (!d || !*d) throw Error("no display (DISPLAY is not set)" + advice);
  // Kept open for the life of the process: an X server resets when its last client
  // leaves, and VTK's own connection made during that reset would abort the program.
  static Display* kept = nullptr;
  if (kept) return;
  kept = XOpenDisplay(d);
  if (!kept) throw Error(std::string("cannot open display '") + d + "'" + advice);
}

}  // namespace vsgrasp
