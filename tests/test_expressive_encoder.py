"""research.expressive_encoder: the expressive encoder never sees a clip the transfer benchmark judges or cuts."""

from npst3_gym.evaluation.transfer import LABELS
from research.expressive_encoder import expressive_clips


def test_the_expressive_data_leave_out_every_clip_the_benchmark_uses(tmp_path):
    names = [f"dataset-1_bow_{style}_001.bvh.gz" for style in (*LABELS, "proud", "not-confident")]
    names += ["dataset-2_walk_normal_001.bvh.gz", "dataset-2_wave-right-hand_active_002.bvh", "README.md"]
    for name in names:
        (tmp_path / "sub" / name).parent.mkdir(exist_ok=True)
        (tmp_path / "sub" / name).touch()
    dataset_2 = ["dataset-2_walk_normal_001.bvh.gz", "dataset-2_wave-right-hand_active_002.bvh"]
    assert sorted(p.name for p in expressive_clips(tmp_path, with_dataset_1=False)) == dataset_2
    chosen = sorted(p.name for p in expressive_clips(tmp_path, with_dataset_1=True))
    assert chosen == sorted([*dataset_2, "dataset-1_bow_proud_001.bvh.gz", "dataset-1_bow_not-confident_001.bvh.gz"])
