"""Commands added by later features (compare, track, sweep, ...) register here."""


def add_commands(sub) -> None:
    return None
