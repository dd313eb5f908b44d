"""NTU RGB+D action classes performed by two people (official README names).

NTU60 has the mutual actions A050–A060; NTU120 adds A106–A120. The action id is the ``Aaaa``
field of a file name ``SsssCcccPpppRrrrAaaa`` (see :class:`irl.data.recording.NtuName`).
"""

from __future__ import annotations

import re

from irl.errors import InvalidParameterError

__all__ = ["TWO_PERSON_ACTIONS", "action_name", "is_two_person", "parse_action_id"]

#: Two-person action id -> official name.
TWO_PERSON_ACTIONS: dict[int, str] = {
    # NTU60
    50: "punching/slapping other person",
    51: "kicking other person",
    52: "pushing other person",
    53: "pat on back of other person",
    54: "point finger at the other person",
    55: "hugging other person",
    56: "giving something to other person",
    57: "touch other person's pocket",
    58: "handshaking",
    59: "walking towards each other",
    60: "walking apart from each other",
    # NTU120 additions
    106: "hit other person with something",
    107: "wield knife towards other person",
    108: "knock over other person (hit with body)",
    109: "grab other person's stuff",
    110: "shoot at other person with a gun",
    111: "step on foot",
    112: "high-five",
    113: "cheers and drink",
    114: "carry something with other person",
    115: "take a photo of other person",
    116: "follow other person",
    117: "whisper in other person's ear",
    118: "exchange things with other person",
    119: "support somebody with one's hand",
    120: "finger-guessing game (playing rock-paper-scissors)",
}

_ID_RE = re.compile(r"[Aa]?0*(\d{1,3})")


def is_two_person(action: int) -> bool:
    """Whether an NTU action id is one of the two-person classes."""
    return int(action) in TWO_PERSON_ACTIONS


def action_name(action: int) -> str:
    """Official name of a two-person NTU action id.

    Raises:
        InvalidParameterError: The id is not a two-person class; the message lists them.
    """
    try:
        return TWO_PERSON_ACTIONS[int(action)]
    except KeyError:
        raise InvalidParameterError(
            f"action {action} is not a two-person NTU class; valid ids: "
            f"{', '.join(f'A{a:03d}' for a in TWO_PERSON_ACTIONS)}"
        ) from None


def parse_action_id(text: str | int) -> int:
    """Parse an action id written as ``107``, ``A107`` or ``a107``.

    Raises:
        InvalidParameterError: The text is not an action id.
    """
    if isinstance(text, int):
        return text
    m = _ID_RE.fullmatch(text.strip())
    if m is None:
        raise InvalidParameterError(f"expected an NTU action id such as 107 or A107, got {text!r}")
    return int(m.group(1))
