"""`ipmpi film` (issue 11, the seed's display film): a playable film of every snapshot of a 2-rank run."""
import h5py

from conftest import run_ipmpi


def test_film_of_a_two_rank_run_has_a_frame_per_snapshot(tmp_path, warm_cache):
    import imageio_ffmpeg
    out = tmp_path / "s.h5"
    run_ipmpi(["sedov_cylindrical", "--quiet", "--set", "run.snapshots=4", "--set", "grid.h=0.03", "--out", out],
              ranks=2, check=0)
    with h5py.File(out, "r") as f:
        snaps = [k for k in f["snapshots"] if f["snapshots"][k].attrs["complete"]]
    film = tmp_path / "s.mp4"
    proc = run_ipmpi(["film", out, "-o", film], timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == str(film)
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(film))     # decodes the whole film
    assert frames == len(snaps) == 6
    assert not list(tmp_path.glob("*.part*"))
    for bad, words in ((["-o", tmp_path / "x.xyz"], "a film is one of"), (["--field", "nope"], "unknown field")):
        proc = run_ipmpi(["film", out] + bad, timeout=120)
        assert proc.returncode == 2 and words in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
