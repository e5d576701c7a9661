#!/usr/bin/env python3
"""granmix's XDMF files opened headless by ParaView (pvbatch): the XDMF of a relaxed state and the
trajectory's temporal collection of a small `granmix run` with output.trajectory_every. Each
loads with N points (the particles, no box corners), and the obvious pipeline (Glyph, sphere,
scaled by radius) renders an image.

Usage: scripts/check_xdmf_paraview.py GRANMIX_EXE [PVBATCH]   (run by /usr/bin/python3)
Exit 0 when every check passes, 1 when one fails, 77 (ctest: skipped) when ParaView's Python
modules are not installed (Debian python3-paraview; the paraview package alone has pvbatch
without them).
"""
import os
import shutil
import subprocess
import sys
import tempfile

# run by pvbatch: argv = [this, --pv, XDMF, N, PNG]
PV_PART = r'''
import sys
from paraview.simple import OpenDataFile, Glyph, Show, GetActiveViewOrCreate, ResetCamera, SaveScreenshot
xdmf, n, png = sys.argv[2], int(sys.argv[3]), sys.argv[4]
r = OpenDataFile(xdmf)
r.UpdatePipeline()
points = r.GetDataInformation().GetNumberOfPoints()
print("points", points, "expected", n)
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
    probe = subprocess.run([pvbatch, "--force-offscreen-rendering", "-c", "import paraview.simple"],
                           capture_output=True, text=True)
    if probe.returncode != 0:
        last = ((probe.stderr or probe.stdout).strip().splitlines() or [""])[-1]
        print("skipped: %s cannot import paraview.simple (Debian package python3-paraview not installed): %s"
              % (pvbatch, last))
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
        for name in ("state_nu0.8000.xdmf", "trajectory.xdmf"):
            png = os.path.join(tmp, name + ".png")
            r = subprocess.run([pvbatch, "--force-offscreen-rendering", script, "--pv", os.path.join(run, name),
                                "126", png], capture_output=True, text=True)
            ok = r.returncode == 0 and os.path.exists(png) and os.path.getsize(png) > 1000
            print(("ok   " if ok else "FAIL ") + name + ": 126 points, image rendered")
            if not ok:
                print(r.stdout[-2000:], r.stderr[-2000:])
            passed, failed = passed + ok, failed + (not ok)
    print("%d passed, %d failed" % (passed, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
