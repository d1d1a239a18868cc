import sys

import pytest
from processes import run


@pytest.mark.slow
def test_import_is_cheap():
    code = (
        "import sys, npst3_gym; "
        "assert 'torch' not in sys.modules and 'pybullet' not in sys.modules, sorted(sys.modules)"
    )
    run([sys.executable, "-c", code], check=True)


@pytest.mark.slow
def test_pure_math_modules_load_no_torch():
    code = (
        "import sys, npst3_gym.core.losses, npst3_gym.core.motion, npst3_gym.motions.styles, "
        "npst3_gym.motions.readers; "
        "heavy = {'torch', 'pybullet', 'scipy', 'pandas', 'ezc3d', 'bvhio'} & set(sys.modules); assert not heavy, heavy"
    )
    run([sys.executable, "-c", code], check=True)
