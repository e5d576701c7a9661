#!/usr/bin/env python3
"""granmix's XDMF files opened headless by ParaView (pvbatch): the XDMF of a relaxed state and the
trajectory's temporal collection of a small `granmix run` with output.trajectory_every. Each
loads with N points (the particles, no box corners), the trajectory with one time step per
frame whose points at its last time are that frame's positions in trajectory.h5 (read by h5py),
and the obvious pipeline (Glyph, sphere, scaled by radius) renders an image.

Usage: scripts/check_xdmf_paraview.py GRANMIX_EXE [PVBATCH]   (run by /usr/bin/python3)
Exit 0 when every check passes, 1 when one fails, 77 (ctest: skipped) when ParaView's Python
modules are not installed (Debian python3-paraview; the paraview package alone has pvbatch
without them), or when there is no X display and no Xvfb (Debian xvfb): Debian's ParaView
renders through GLX only (no EGL or OSMesa), so without DISPLAY the check starts one Xvfb with a
24-bit screen (xvfb-run's default 8-bit screen has no GLX visual ParaView accepts) for all its
pvbatch runs, and stops it at the end (one xvfb-run per pvbatch failed now and then).
"""
import os
import shutil
import subprocess
import sys
import tempfile

import h5py

# run by pvbatch: argv = [this, --pv, XDMF, N, PNG]
PV_PART = r'''
import sys
from paraview.simple import OpenDataFile, Glyph, Show, GetActiveViewOrCreate, ResetCamera, SaveScreenshot
from paraview import servermanager
xdmf, n, png = sys.argv[2], int(sys.argv[3]), sys.argv[4]
r = OpenDataFile(xdmf)
times = list(r.TimestepValues) if hasattr(r.TimestepValues, "__len__") else [r.TimestepValues]
if times:
    r.UpdatePipeline(times[-1])
else:  # a single grid whose one Time ParaView does not list as a time step
    r.UpdatePipeline()
    times = [None]
points = r.GetDataInformation().GetNumberOfPoints()
print("points", points, "expected", n)
print("frames", len(times))
last = servermanager.Fetch(r).GetPoints()
for i in (0, n - 1):
    print("point", i, " ".join(repr(c) for c in last.GetPoint(i)))
if points != n:
    sys.exit(1)
g = Glyph(Input=r, GlyphType="Sphere")
g.ScaleArray = ["POINTS", "radius"]
g.ScaleFactor = 2.0  # the sphere source's radius is 0.5
g.GlyphMode = "All Points"
Show(g)
view = GetActiveViewOrCreate("RenderView")
ResetCamera()
SaveScreenshot(png, view, ImageResolution=[320, 240])
'''


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    exe = sys.argv[1]
    pvbatch = sys.argv[2] if len(sys.argv) == 3 else shutil.which("pvbatch")
    if not pvbatch:
        print("skipped: pvbatch not found (Debian package paraview)")
        return 77
    pv = [pvbatch, "--force-offscreen-rendering"]
    if os.environ.get("DISPLAY"):
        return check(pv, exe)
    xvfb = shutil.which("Xvfb")
    if not xvfb:
        print("skipped: no DISPLAY and no Xvfb (Debian package xvfb) to render with %s" % pvbatch)
        return 77
    read_fd, write_fd = os.pipe()
    server = subprocess.Popen([xvfb, "-displayfd", str(write_fd), "-screen", "0", "640x480x24", "-nolisten", "tcp", "-noreset"],
                              pass_fds=(write_fd,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write_fd)
    try:
        with os.fdopen(read_fd) as fh:
            display = fh.readline().strip()  # the server writes its display number when it is ready
        if not display:
            print("FAIL Xvfb did not start")
            return 1
        os.environ["DISPLAY"] = ":" + display
        return check(pv, exe)
    finally:
        server.terminate()
        server.wait()


def check(pv, exe):
    probe = subprocess.run(pv + ["-c", "import paraview.simple"],
                           capture_output=True, text=True)
    if probe.returncode != 0:
        last = ((probe.stderr or probe.stdout).strip().splitlines() or [""])[-1]
        print("skipped: %s cannot import paraview.simple (Debian package python3-paraview not installed): %s"
              % (pv[0], last))
        return 77
    failed = passed = 0
    with tempfile.TemporaryDirectory() as tmp:
        script = os.path.join(tmp, "pv_part.py")
        with open(script, "w") as fh:
            fh.write(PV_PART)
        cfg = os.path.join(tmp, "run.toml")
        with open(cfg, "w") as fh:
            fh.write("[mixture]\nn_a = 120\nn_b = 6\n[protocol]\nnu_states = [0.80]\nremove_fines_state = false\n"
                     "[output]\ntrajectory_every = 500\n")
        run = os.path.join(tmp, "run")
        subprocess.run([exe, "run", cfg, "--out", run], check=True, stdout=subprocess.DEVNULL)
        for name, h5 in (("state_nu0.8000.xdmf", "state_nu0.8000.h5"), ("trajectory.xdmf", "trajectory.h5")):
            png = os.path.join(tmp, name + ".png")
            for attempt in range(4):
                r = subprocess.run(pv + [script, "--pv", os.path.join(run, name), "126", png],
                                   capture_output=True, text=True)
                # an X server resets when its last client leaves, and a connection during the
                # reset fails ("bad X server connection"; Xvfb runs with -noreset, this is the
                # belt to those braces): that is the display, not the file; again
                if "bad X server connection" not in r.stderr:
                    break
                print("retry %s: bad X server connection" % name)
            ok = r.returncode == 0 and os.path.exists(png) and os.path.getsize(png) > 1000
            with h5py.File(os.path.join(run, h5), "r") as f:
                pos = f["/particles/trajectory/position/value"][()]
            # the XDMF of the trajectory may list fewer frames than the file once it holds more than
            # 32 (rewritten when it grew by a tenth); the run's last rewrite lists all of them
            got = {}
            for line in r.stdout.splitlines():
                w = line.split()
                if w[:1] == ["frames"]:
                    got["frames"] = int(w[1])
                elif w[:1] == ["point"]:
                    got[int(w[1])] = [float(x) for x in w[2:5]]
            ok = ok and got.get("frames") == (pos.shape[0] if name.startswith("trajectory") else 1)
            for i in (0, 125):
                ok = ok and i in got and all(abs(a - b) <= 1e-12 * max(1.0, abs(b)) for a, b in zip(got[i], pos[-1, i]))
            print(("ok   " if ok else "FAIL ") + name + ": 126 points, %d frame(s), the last frame's positions, image rendered"
                  % pos.shape[0])
            if not ok:
                print(r.stdout[-2000:], r.stderr[-2000:])
            passed, failed = passed + ok, failed + (not ok)
    print("%d passed, %d failed" % (passed, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
