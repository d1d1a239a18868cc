import gzip

import numpy as np
import pytest

from npst3_gym.motions.readers import c3d_labels, read_bvh, read_c3d, read_csv, read_motion, read_vicon_log


def test_c3d_marker_of_a_cmu_trial(human_motion):
    path = human_motion / "cmu_mocap_c3d" / "85_02.c3d"
    recording = read_c3d(path, "RFIN")
    assert recording.rate_hz == 120.0
    assert recording.positions_mm.shape == (810, 3)
    assert "RFIN" in c3d_labels(path)
    # z up, mm: a hand is between the floor and 2.5 m, and this trial goes down to the floor
    assert 0 < recording.positions_mm[:, 2].min() < 100 and recording.positions_mm[:, 2].max() < 2500
    motion = recording.resampled()
    assert motion.shape[0] == 68  # 6.74 s at 10 Hz


def test_c3d_unknown_marker_lists_the_labels(human_motion):
    with pytest.raises(ValueError, match="RFIN"):
        read_c3d(human_motion / "cmu_mocap_c3d" / "85_02.c3d", "XHAND")


def test_bvh_hand_of_a_bandai_namco_clip(human_motion):
    path = human_motion / "bandai_namco_bvh" / "dataset-1" / "data" / "dataset-1_bye_happy_001.bvh.gz"
    recording = read_bvh(path, "Hand_R")
    assert recording.rate_hz == pytest.approx(30.0, rel=1e-3)
    hand = recording.positions_mm
    assert hand.ndim == 2 and hand.shape[1] == 3 and hand.shape[0] > 30
    # z up after conversion: a waving hand is roughly at shoulder height of a ~1.7 m actor
    assert 800 < np.median(hand[:, 2]) < 2200
    assert np.ptp(hand, axis=0).max() > 100  # it waves


def test_bvh_unknown_joint(human_motion):
    path = human_motion / "bandai_namco_bvh" / "dataset-1" / "data" / "dataset-1_bye_happy_001.bvh.gz"
    with pytest.raises(ValueError, match="Hand_R"):
        read_bvh(path, "Flipper")


BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Hand
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 1 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.5
0 100 0 0 0 0 0 0 0
1 100 0 90 0 0 0 0 0
2 100 0 0 0 0 0 0 0
"""


def test_bvh_forward_kinematics_on_a_tiny_skeleton(tmp_path):
    path = tmp_path / "tiny.bvh.gz"
    with gzip.open(path, "wt") as handle:
        handle.write(BVH)
    recording = read_bvh(path, "Hand", unit="cm", z_up=False)
    assert recording.rate_hz == 2.0
    # frame 0: hips at y=100 cm, hand 10 cm above; frame 1: hips turned 90 deg about z, hand to -x
    np.testing.assert_allclose(recording.positions_mm[0], [0, 1100, 0], atol=1e-3)
    np.testing.assert_allclose(recording.positions_mm[1], [10 - 100, 1000, 0], atol=1e-3)
    z_up = read_bvh(path, "Hand", unit="cm").positions_mm
    np.testing.assert_allclose(z_up[0], [0, 0, 1100], atol=1e-3)


def test_csv_with_header_time_and_unit(tmp_path):
    path = tmp_path / "demo.csv"
    path.write_text("t,X,Y,Z\n0.0,0.1,0.2,0.3\n0.5,0.2,0.2,0.3\n1.0,0.3,0.2,0.3\n")
    recording = read_csv(path, unit="m")
    np.testing.assert_allclose(recording.positions_mm[:, 0], [100, 200, 300])
    np.testing.assert_allclose(recording.resampled()[:, 0], np.linspace(100, 300, 11))


def test_csv_without_header_needs_a_rate(tmp_path):
    path = tmp_path / "plain.csv"
    path.write_text("0,0,0\n10,0,0\n20,0,0\n")
    with pytest.raises(ValueError, match="rate_hz"):
        read_csv(path)
    assert read_csv(path, rate_hz=10).positions_mm.shape == (3, 3)


def test_csv_wrong_columns(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("a,b\n1,2\n3,4\n")
    with pytest.raises(ValueError, match="x, y, z"):
        read_csv(path, rate_hz=10)


def test_csv_non_numeric(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("x,y,z\n1,2,3\n4,five,6\n")
    with pytest.raises(ValueError, match="numbers"):
        read_csv(path, rate_hz=10)


def test_vicon_log(tmp_path):
    path = tmp_path / "demo.log"
    rows = [f"anonymous:0 1600000000 {i * 10_000_000} {0.1 + i * 0.001} 1.0 0.5" for i in range(5)]
    path.write_text("name ts   x y z   roll pitch yaw  err delay\n" + "\n".join(rows) + "\n")
    recording = read_vicon_log(path)
    assert recording.rate_hz == 100.0
    np.testing.assert_allclose(recording.timestamps_s, np.arange(5) * 0.01)
    np.testing.assert_allclose(recording.positions_mm[:, 0], 100 + np.arange(5))


def test_vicon_log_bad_header(tmp_path):
    path = tmp_path / "x.log"
    path.write_text("hello\n")
    with pytest.raises(ValueError, match="Vicon"):
        read_vicon_log(path)


def test_unknown_format_and_missing_file(tmp_path):
    with pytest.raises(ValueError, match="unknown motion format"):
        read_motion(tmp_path / "motion.xyz")
    with pytest.raises(FileNotFoundError):
        read_motion(tmp_path / "motion.csv")


def test_a_truncated_c3d_is_refused_not_read_short(human_motion, tmp_path):
    whole = (human_motion / "cmu_mocap_c3d" / "85_02.c3d").read_bytes()
    cut = tmp_path / "cut.c3d"
    cut.write_bytes(whole[: len(whole) // 3])
    with pytest.raises(ValueError, match="truncated C3D"):
        read_c3d(cut, "RFIN")


def test_the_cli_reads_a_bvh_content_by_the_joint_given(tmp_path, capsys):
    from npst3_gym.cli import main

    path = tmp_path / "tiny.bvh.gz"
    with gzip.open(path, "wt") as handle:
        handle.write(BVH)
    command = ["stylize", "--content", str(path), "--iterations", "2", "--out", str(tmp_path / "out")]
    assert main(command) == 2 and "no joint 'Hand_R'" in capsys.readouterr().err
    assert main([*command, "--joint", "Hand"]) == 0
