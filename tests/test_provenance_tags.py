"""The inputs table's PUB/EST/FIT tags: a value the scenario file sets takes the provenance its
file writes beside it (a template's comment for every appendage made from it)."""

from jitterlab.config import load_scenario
from jitterlab.provenance import comment_tags, resolved_parameters


def test_tags_come_from_the_scenario_files_comments():
    rows = {r.key: r for r in resolved_parameters(load_scenario("hst-1993"))}
    assert rows["orbit.altitude"].tag == "PUB"                                     # hst-1993's own line
    assert rows["orbit.inclination"].tag == "PUB"                                  # inherited from hst-1990
    assert rows["spacecraft.appendages.-V2.stiffness_factor"].tag == "FIT"         # CHOSEN TO MATCH
    assert rows["spacecraft.appendages.+V2.blanket.shear_stiffness"].tag == "FIT"  # from the template
    assert rows["spacecraft.appendages.+V2.drum.brake"].tag == "PUB"               # the 1993 brake
    assert "CHOSEN TO MATCH" in rows["spacecraft.appendages.-V2.stiffness_factor"].source


def test_comment_tags_reads_text_only():
    text = '[a."+V2".b]\nx = "1 # not a comment"  # EST: an estimate\n[[c]]\ny = 1  # PUB\nz = 2\n'
    assert comment_tags(text) == {"a.+V2.b.x": ("EST", "EST: an estimate")}
