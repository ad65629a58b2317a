"""lettersim.data_dir / data_path: the data is found by name, never by the working directory."""

import pytest

import lettersim
from lettersim import paths
from lettersim.paths import DataNotFound, data_dir, data_path


def test_checkout_data_without_the_variable(monkeypatch, tmp_path):
    monkeypatch.delenv("LETTERSIM_DATA", raising=False)
    monkeypatch.chdir(tmp_path)  # the working directory plays no part
    assert data_dir() == paths.CHECKOUT_DATA
    assert (data_dir() / "demos" / "demos_20ms.npz").is_file()
    assert data_path("demos", "demos_20ms.npz") == data_dir() / "demos" / "demos_20ms.npz"
    assert data_path("demos", "demos_20ms").with_suffix(".json").is_file()  # a stem, as Dataset.load takes
    assert lettersim.data_dir is data_dir and lettersim.data_path is data_path


def test_the_variable_wins(monkeypatch, tmp_path):
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "plt.pt").write_bytes(b"x")
    monkeypatch.setenv("LETTERSIM_DATA", str(tmp_path))
    assert data_dir() == tmp_path.resolve()
    assert data_path("models", "plt.pt") == tmp_path.resolve() / "models" / "plt.pt"


def test_variable_pointing_nowhere(monkeypatch, tmp_path):
    monkeypatch.setenv("LETTERSIM_DATA", str(tmp_path / "nowhere"))
    with pytest.raises(DataNotFound, match="LETTERSIM_DATA=.*nowhere is not a folder.*copy of the lettersim"):
        data_dir()


def test_installed_copy_without_data_says_where_it_looked(monkeypatch, tmp_path):
    monkeypatch.delenv("LETTERSIM_DATA", raising=False)
    monkeypatch.setattr(paths, "CHECKOUT_DATA", tmp_path / "site-packages" / "data")
    with pytest.raises(DataNotFound) as err:
        data_dir()
    msg = str(err.value)
    assert str(tmp_path / "site-packages" / "data") in msg and "LETTERSIM_DATA" in msg and "data/" in msg


@pytest.mark.parametrize(
    ("parts", "command"),
    [
        (("demos", "demos_20ms.npz"), "python -m lettersim collect --out data/demos"),
        (("identified_params.json",), "python -m lettersim sysid"),
        (("models", "conv.pt"), "python -m lettersim train --model {conv,md,plt}"),
        (("models", "plain", "md.pt"), "--input-noise 0"),
        (("sweep", "summary.json"), "python -m lettersim study sweep --out data/sweep"),
    ],
)
def test_missing_file_names_the_path_and_the_command(monkeypatch, tmp_path, parts, command):
    monkeypatch.setenv("LETTERSIM_DATA", str(tmp_path))
    with pytest.raises(DataNotFound) as err:
        data_path(*parts)
    msg = str(err.value)
    assert str(tmp_path.resolve().joinpath(*parts)) in msg
    assert command in msg
    assert isinstance(err.value, FileNotFoundError)


def test_identified_params_default_follows_the_data_folder(monkeypatch, tmp_path):
    from lettersim.sysid import default_path, identified_or_nominal

    monkeypatch.setenv("LETTERSIM_DATA", str(tmp_path))
    assert default_path() == tmp_path.resolve() / "identified_params.json"
    with pytest.warns(UserWarning, match="not found: using the nominal"):
        assert identified_or_nominal() == (lettersim.TRUE_MASTER, lettersim.TRUE_SLAVE)
