import base64
import json
import os
import pickle
import zipfile

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("MUJOCO_GL", "egl")


class _Payload:
    """Unpickling it creates a file: evidence that code from a zip ran."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def _tamper_zip(src, dst, marker):
    """Copy the SB3 zip ``src`` to ``dst`` with a ``policy_class`` whose unpickling
    creates the file ``marker``."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "data":
                meta = json.loads(data)
                meta["policy_class"] = {
                    ":type:": "<class 'abc.ABCMeta'>",
                    ":serialized:": base64.b64encode(pickle.dumps(_Payload(marker))).decode(),
                }
                data = json.dumps(meta).encode()
            zout.writestr(item, data)


@pytest.fixture
def tamper_ppo_zip():
    """``tamper_ppo_zip(src, dst, marker)``: a PPO zip that runs code if unpickled."""
    return _tamper_zip
