"""Values remembered by key across calls, for pure functions whose each row does not depend on its batch."""

from __future__ import annotations

from collections.abc import Callable, Hashable, Sequence


def remembered(cache: dict, keys: Sequence[Hashable], compute: Callable[[list], Sequence], limit: int) -> list:
    """Return the values of `keys`, computing only those `cache` lacks (`compute(missing keys)`, one value each) and
    keeping them there; a cache past `limit` entries starts afresh. It is read once per call, so a clear by this call
    or by a search in another thread loses none of the call's own values."""
    known = {key: cache.get(key) for key in keys}
    missing = [key for key, value in known.items() if value is None]
    if missing:
        new = dict(zip(missing, compute(missing)))
        known |= new
        if len(cache) + len(new) > limit:
            cache.clear()
        cache.update(new)
    return [known[key] for key in keys]
