"""A Field's kinds and bounds, and the group helpers every declared group is read through."""

from absl.testing import absltest

from rlff import fields
from rlff.fields import Field


class FieldTest(absltest.TestCase):

  def test_each_kind_takes_its_values_and_names_what_it_refuses(self):
    self.assertIsNone(Field(True, "").problem("g.flag", False))
    self.assertEqual(Field(True, "").problem("g.flag", 1), "g.flag must be true or false, got 1")
    self.assertIsNone(Field("a", "", choices=("a", "b")).problem("g.c", "b"))
    self.assertEqual(Field("a", "", choices=("a", "b")).problem("g.c", "z"),
                     "g.c must be one of a, b, got 'z'")
    self.assertIsNone(Field((64, 64), "").problem("g.h", (8,)))
    self.assertIn("non-empty tuple of positive integers", Field((64,), "").problem("g.h", (0,)))
    self.assertEqual(Field("", "").problem("g.path", 3), "g.path must be a string, got 3")
    self.assertEqual(Field(0, "", choices=(0, 1)).problem("g.lag", True),
                     "g.lag must be one of 0, 1, got True")
    unset = Field(None, "", low=1, integer=True, unset=int, hint="(actors)")
    self.assertIsNone(unset.problem("g.n", None))
    self.assertEqual(unset.problem("g.n", 0), "g.n must be an integer >= 1 (actors) (or unset: "
                     "the method's or the machine's), got 0")

  def test_numbers_and_their_bounds(self):
    weight = Field(0.5, "", low=0)
    self.assertIsNone(weight.problem("g.w", 0))
    self.assertEqual(weight.problem("g.w", -1.0), "g.w must be >= 0, got -1.0")
    self.assertEqual(weight.problem("g.w", float("nan")), "g.w must be >= 0, got nan")
    self.assertEqual(weight.problem("g.w", True), "g.w must be >= 0, got True")
    share = Field(0.2, "", low=0, high=1, low_open=True, high_open=True)
    self.assertEqual(share.problem("g.q", 1), "g.q must be in (0, 1), got 1")
    self.assertIsNone(share.problem("g.q", 0.5))
    count = Field(4, "", low=4, integer=True)
    self.assertEqual(count.problem("g.n", 4.0), "g.n must be an integer >= 4, got 4.0")
    self.assertIsNone(count.problem("g.n", 9))
    signed = Field(0.5, "")  # No bound: a cost as well as a weight.
    self.assertIsNone(signed.problem("g.b", -3.0))
    self.assertEqual(signed.problem("g.b", float("inf")), "g.b must be a finite number, got inf")

  def test_a_group_is_read_from_its_declaration(self):
    declared = {"w": Field(0.5, "", low=0), "mode": Field("a", "", choices=("a", "b"),
                                                          before="b")}
    group = fields.group(declared)
    self.assertEqual(group.to_dict(), {"w": 0.5, "mode": "a"})
    self.assertIsNone(fields.check_group("g", declared, group))
    group.w = -2.0
    self.assertEqual(fields.check_group("g", declared, group), "g.w must be >= 0, got -2.0")
    self.assertEqual(fields.before_values("g", declared), {"g.w": 0.5, "g.mode": "b"})
    self.assertEqual(fields.values_of(group, {"mode": declared["mode"]}), {"mode": "a"})


if __name__ == "__main__":
  absltest.main()
