"""``ipmpi film FILE [--field rho] [-o out.mp4] [--fps 8]``: the seed's "display film", every complete
snapshot of a run drawn as ``ipmpi plot`` draws it, one frame each, encoded by matplotlib's animation
writer with ffmpeg (Debian's ``ffmpeg`` where installed, else the binary of the imageio-ffmpeg wheel).

Returns 0 (the film's path on stdout), or 2 with one message for a bad file, field or output name.
"""
import argparse
import os
import shutil
import sys

from .plot import PlotError, _open_read, snapshot_figure

FORMATS = (".mp4", ".mkv", ".avi", ".mov", ".gif")


def ffmpeg_path():
    """The ffmpeg binary: one on PATH, else imageio-ffmpeg's; None if neither is there."""
    found = shutil.which("ffmpeg")
    if found:
        return found
    try:
        import imageio_ffmpeg
        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return None


def complete_snapshots(path):
    """Numbers of the complete snapshots of an output file, in order."""
    with _open_read(path) as f:
        if "snapshots" not in f:
            raise PlotError(f"{path} is not an ipmpi output file (no /snapshots)")
        return [int(k) for k in sorted(f["snapshots"]) if f["snapshots"][k].attrs.get("complete", False)]


def write_film(path, field="rho", out=None, fps=8, dpi=100):
    """Encode every complete snapshot of `path` into the film `out`; returns (out, frames)."""
    import matplotlib
    from matplotlib.animation import FFMpegWriter

    path = os.fspath(path)
    out = os.fspath(out) if out else os.path.splitext(path)[0] + (".mp4" if field == "rho" else f"_{field}.mp4")
    if os.path.splitext(out)[1].lower() not in FORMATS:
        raise PlotError(f"-o {out}: a film is one of {', '.join(FORMATS)}")
    if os.path.isdir(out):
        raise PlotError(f"-o {out}: is a directory")
    names = complete_snapshots(path)
    if not names:
        raise PlotError(f"{path} holds no complete snapshot")
    exe = ffmpeg_path()
    if exe is None:
        raise PlotError("no ffmpeg: install Debian's ffmpeg or the Python package imageio-ffmpeg "
                        "(make setup installs the latter)")
    matplotlib.rcParams["animation.ffmpeg_path"] = exe
    first = snapshot_figure(path, field=field, snapshot=names[0])
    writer = FFMpegWriter(fps=fps, codec="h264" if out.lower().endswith((".mp4", ".mkv", ".mov")) else None,
                          extra_args=["-pix_fmt", "yuv420p"] if out.lower().endswith((".mp4", ".mov")) else None)
    part = out + ".part" + os.path.splitext(out)[1]
    try:
        with writer.saving(first, part, dpi):
            for k, name in enumerate(names):
                # each frame is the picture `ipmpi plot` draws (same size: the same figure layout)
                writer.fig = first if k == 0 else snapshot_figure(path, field=field, snapshot=name)
                writer.grab_frame()
        os.replace(part, out)
    except (OSError, RuntimeError, ValueError) as exc:
        if os.path.exists(part):
            os.unlink(part)
        raise PlotError(f"cannot write the film {out}: {exc}") from None
    return out, len(names)


def _parser():
    p = argparse.ArgumentParser(prog="ipmpi film", allow_abbrev=False,
                                description="Draw every complete snapshot of an ipmpi output file into a film.")
    p.add_argument("file", metavar="FILE", help="ipmpi HDF5 output file")
    p.add_argument("--field", default="rho", help="particle field to show (default rho)")
    p.add_argument("-o", "--out", default=None, metavar="MP4",
                   help="the film (default: FILE's stem + .mp4; also .mkv, .avi, .mov, .gif)")
    p.add_argument("--fps", type=int, default=8, help="frames per second (default 8)")
    return p


def main_film(argv=None):
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 2
    if args.fps < 1:
        print("ipmpi film: error: --fps must be at least 1", file=sys.stderr)
        return 2
    try:
        out, n = write_film(args.file, field=args.field, out=args.out, fps=args.fps)
    except PlotError as exc:
        print(f"ipmpi film: error: {exc}", file=sys.stderr)
        return 2
    print(out)
    print(f"ipmpi film: {n} frames", file=sys.stderr)
    return 0
