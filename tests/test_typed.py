from dataclasses import dataclass
from typing import Literal

import pytest

from infantroll.typed import SettingError, check_fields, reject_unknown, setting, setting_rows


@dataclass(frozen=True)
class Toy:
    rate: float = 0.5
    count: int = 2
    flag: bool = False
    name: str = "a"
    widths: tuple[int, ...] = (4, 4)
    age: float | None = None
    mode: Literal["fast", "strict"] = "fast"

    def __post_init__(self):
        check_fields(self, "toy.")


def test_values_of_the_annotated_types_pass_and_are_normalised():
    toy = Toy(rate=1, count=3.0, widths=[8, 16], age=2)
    assert toy.rate == 1.0 and isinstance(toy.rate, float)
    assert toy.count == 3 and isinstance(toy.count, int)
    assert toy.widths == (8, 16) and toy.age == 2.0 and Toy(age=None).age is None


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"rate": "abc"}, "toy.rate='abc' is not allowed; expected a finite number"),
    ({"rate": True}, "toy.rate=True is not allowed; expected a finite number"),
    ({"rate": float("nan")}, "toy.rate=nan is not allowed; expected a finite number"),
    ({"count": 2.5}, "toy.count=2.5 is not allowed; expected an integer"),
    ({"flag": 1}, "toy.flag=1 is not allowed; expected true or false"),
    ({"name": 3}, "toy.name=3 is not allowed; expected a string"),
    ({"widths": [4, "x"]}, "toy.widths=[4, 'x'] is not allowed; expected a list of integers"),
    ({"widths": 4}, "toy.widths=4 is not allowed; expected a list of integers"),
    ({"age": "old"}, "toy.age='old' is not allowed; expected a finite number or none"),
    ({"mode": "turbo"}, "toy.mode='turbo' is not allowed; expected one of ['fast', 'strict']"),
])
def test_a_wrong_type_is_one_line_naming_key_value_and_allowed(kwargs, message):
    with pytest.raises(SettingError) as err:
        Toy(**kwargs)
    assert str(err.value) == message


@dataclass(frozen=True)
class Bounded:
    rate: float = setting(0.5, ge=0, le=1, doc="A fraction.")
    count: int = setting(2, gt=0, doc="How many.")
    colour: str = setting("red", choices=("red", "blue"), doc="A colour.")
    lazy: str = setting("a", choices=lambda: ("a", "b"), doc="Read when checked.")

    def __post_init__(self):
        check_fields(self, "b.")


@dataclass(frozen=True)
class Outer:
    inner: Bounded = setting(default_factory=Bounded, doc="")
    seed: int = setting(0, doc="A seed.")


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"rate": 1.5}, "b.rate=1.5 is not allowed; expected a number in [0, 1]"),
    ({"rate": -1}, "b.rate=-1 is not allowed; expected a number in [0, 1]"),
    ({"count": 0}, "b.count=0 is not allowed; expected an integer > 0"),
    ({"colour": "green"}, "b.colour='green' is not allowed; expected one of ['red', 'blue']"),
    ({"lazy": "c"}, "b.lazy='c' is not allowed; expected one of ['a', 'b']"),
])
def test_bounds_and_choices_of_a_setting_are_checked_after_the_type(kwargs, message):
    with pytest.raises(SettingError) as err:
        Bounded(**kwargs)
    assert str(err.value) == message
    assert Bounded(rate=1, count=1, colour="blue", lazy="b").rate == 1.0


def test_setting_rows_list_nested_fields_by_dotted_path_with_docs():
    rows = setting_rows(Outer)
    assert [r.path for r in rows] == ["inner.rate", "inner.count", "inner.colour",
                                      "inner.lazy", "seed"]
    assert rows[0].doc == "A fraction." and rows[0].default == 0.5
    assert rows[0].allowed == "a finite number in [0, 1]"
    assert rows[2].allowed == "one of red, blue" and rows[3].allowed == "one of a, b"


def test_reject_unknown_names_every_bad_key_and_lists_the_allowed_ones():
    reject_unknown(["a"], ["a", "b"])
    with pytest.raises(SettingError) as err:
        reject_unknown(["x", "a", "y"], ["b", "a"], "in [t]")
    assert str(err.value) == "unknown setting 'x', 'y' in [t]; allowed: a, b"
