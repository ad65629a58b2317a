"""lettersim.identified: the identified-parameters file round-trips; lettersim.sysid re-exports it."""

import lettersim.sysid as sysid
from lettersim import identified
from lettersim.params import TRUE_MASTER, TRUE_SLAVE


def test_round_trip_and_reexports(tmp_path):
    path = identified.save_identified(TRUE_MASTER.with_(d_nms_rad=0.011), TRUE_SLAVE, tmp_path / "p.json", seed=3)
    master, slave = identified.load_identified(path)
    assert master.d_nms_rad == 0.011 and slave == TRUE_SLAVE
    for name in ("default_path", "identified_or_nominal", "load_identified", "save_identified"):
        assert getattr(sysid, name) is getattr(identified, name)
