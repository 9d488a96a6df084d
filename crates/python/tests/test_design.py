"""Design from a file, keyword arguments and a dict, validated with the CLI's messages."""

import pytest

import hsm_gpu as hsm
from conftest import PAPER, cli

PAPER_INITIAL = dict(
    r_a=1000.0, lambda_max=800.0, h=220.0, beta=30.0, psi=83.6, l=992.8, r_b=165.0, alpha=0.0
)


def test_load_reads_the_file_units():
    d = hsm.Design.load(PAPER["initial"])
    # Angles are held in radians: degrees come back within an ulp.
    assert d.values() == pytest.approx(PAPER_INITIAL, rel=1e-15)
    assert (d.h, d.beta, d.psi, d.l, d.r_b, d.alpha) == pytest.approx((220.0, 30.0, 83.6, 992.8, 165.0, 0.0), rel=1e-15)
    assert d.origin == str(PAPER["initial"])


def test_keywords_dict_and_file_give_the_same_design():
    a = hsm.Design(**PAPER_INITIAL)
    b = hsm.Design.from_dict(PAPER_INITIAL)
    c = hsm.Design.load(PAPER["initial"])
    assert a.to_toml() == b.to_toml() == c.to_toml()
    assert hsm.Design.from_dict(c.to_dict()).to_toml() == c.to_toml()


def test_tables_are_dicts():
    d = hsm.Design(**PAPER_INITIAL, budget={"link": 5.0}, region={"levels": 3})
    assert d.to_dict()["budget"]["link"] == 5.0
    assert hsm.geaf(d, backend="cpu")["poses"] > 0


@pytest.mark.parametrize(
    "override, words",
    [
        ({"h": -1.0}, ["h", "-1"]),
        ({"beta": 95.0}, ["beta", "95"]),
        ({"l": float("inf")}, ["l"]),
        ({"bogus": 1.0}, ["bogus"]),
        ({"budget": {"link": -3.0}}, ["link"]),
    ],
)
def test_bad_values_raise_value_error_naming_the_field(override, words):
    with pytest.raises(ValueError) as e:
        hsm.Design(**{**PAPER_INITIAL, **override})
    for w in words:
        assert w in str(e.value)


def test_a_missing_field_is_named():
    values = dict(PAPER_INITIAL)
    del values["psi"]
    with pytest.raises(ValueError, match=r"^dict: missing field `psi`$"):
        hsm.Design.from_dict(values)
    with pytest.raises(ValueError, match=r"^Design\(\.\.\.\): unknown field `bogus`"):
        hsm.Design(**PAPER_INITIAL, bogus=1.0)


def test_a_value_of_the_wrong_type_is_named():
    with pytest.raises(ValueError, match=r"field `h`: invalid type: string \"wide\", expected f64"):
        hsm.Design(**{**PAPER_INITIAL, "h": "wide"})
    with pytest.raises(ValueError, match=r"field `region.levels`: invalid type"):
        hsm.Design(**PAPER_INITIAL, region={"levels": "three"})
    with pytest.raises(ValueError, match="not a finite number"):
        hsm.Design(**{**PAPER_INITIAL, "l": float("nan")})


def test_the_message_is_the_clis(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(PAPER["initial"].read_text().replace("r_b = 165.0", "r_b = -5.0"))
    r = cli("geaf", "--design", str(bad), expect=2)
    with pytest.raises(ValueError) as e:
        hsm.Design.load(bad)
    assert r.stderr.strip().splitlines()[-1] == f"error: {e.value}"


def test_a_missing_file_is_bad_input(tmp_path):
    with pytest.raises(ValueError, match="nothing.toml"):
        hsm.Design.load(tmp_path / "nothing.toml")
