"""A method's declaration refuses what cannot work: an input only a part provides, read without
that part; a loss is a part's, and the declaration says whether a method adds one."""

from absl.testing import absltest

from rlff.methods import rewards
from rlff.methods.method import Method, Part


class MethodTest(absltest.TestCase):

  def test_an_input_only_a_part_gives_needs_that_part(self):
    with self.assertRaisesRegex(ValueError, r"reads \['model_reward'\], which only a part"):
      Method("bad", _reads_model_reward)
    with self.assertRaisesRegex(ValueError, r"reads \['guidance_reward'\]"):
      Method("bad", rewards.ircr_reward, part=Part("m", "C", provides=("model_reward",)))
    ok = Method("ok", rewards.ircr_reward, part=Part("m", "C", provides=("guidance_reward",)))
    self.assertFalse(ok.adds_loss)

  def test_the_declaration_says_whether_it_adds_a_loss(self):
    self.assertTrue(Method("l", rewards.ppo_reward, part=Part("m", "C", adds_loss=True)).adds_loss)
    self.assertFalse(Method("r", rewards.ppo_reward).adds_loss)

  def test_a_part_is_built_from_its_module_by_name_with_the_methods_fields(self):
    step = object()
    part = Part("tests.methods.test_method", "FakePart").build(3, 1, 4, {"k": 2}, seed=7,
                                                                 loss_step=step)
    self.assertIsInstance(part, FakePart)
    self.assertEqual(part.args, (3, 1, 4, {"k": 2}, 7, step))


def _reads_model_reward(model_reward):
  return model_reward, {}


class FakePart:

  def __init__(self, *args):
    self.args = args


if __name__ == "__main__":
  absltest.main()
