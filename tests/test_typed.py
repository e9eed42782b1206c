from dataclasses import dataclass
from typing import Literal

import pytest

from infantroll.typed import SettingError, check_fields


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
