"""Open lists for best-first search: FIFO buckets of equal keys, and FD-style alternation.

Keys are few and repeat (heuristic values, f-values), so items sit in one deque per key and
only the distinct keys go through a heap; an item costs a deque append and pop, not a heap
operation on a tuple.  Ties go first-in first-out, which with successors generated in a
fixed order makes every run expand the same states in the same order.
"""

from __future__ import annotations

import heapq
from collections import deque
from collections.abc import Hashable
from typing import Generic, TypeVar

Item = TypeVar("Item")


class BucketQueue(Generic[Item]):
    __slots__ = ("_buckets", "_keys", "_size")

    def __init__(self) -> None:
        self._buckets: dict[Hashable, deque[Item]] = {}
        self._keys: list = []
        self._size = 0

    def __len__(self) -> int:
        return self._size

    def push(self, key, item: Item) -> None:
        bucket = self._buckets.get(key)
        if bucket is None:
            self._buckets[key] = bucket = deque()
            heapq.heappush(self._keys, key)
        bucket.append(item)
        self._size += 1

    def pop(self) -> Item:
        """The oldest item of the smallest key; the queue must not be empty."""
        key = self._keys[0]
        bucket = self._buckets[key]
        item = bucket.popleft()
        if not bucket:
            del self._buckets[key]
            heapq.heappop(self._keys)
        self._size -= 1
        return item


class AlternationQueue(Generic[Item]):
    """A regular and a preferred-successor queue, popped in turn (Fast Downward's eager
    alternation open list, without boosting).

    Every item goes into the regular queue, items reached by a preferred action also into
    the preferred one; the two take turns while both hold items.  Boosting the preferred
    queue after progress (Fast Downward's lazy-search default) was measured on the
    benchmarks: it saves half the expansions on blocks, and costs 120x on miconic-fulladl
    f10-0, where the preferred actions circle on a plateau.
    """

    __slots__ = ("regular", "preferred", "_turn")

    def __init__(self) -> None:
        self.regular: BucketQueue[Item] = BucketQueue()
        self.preferred: BucketQueue[Item] = BucketQueue()
        self._turn = 0

    def __len__(self) -> int:
        return len(self.regular) + len(self.preferred)

    def push(self, key, item: Item, preferred: bool) -> None:
        self.regular.push(key, item)
        if preferred:
            self.preferred.push(key, item)

    def pop(self) -> Item:
        self._turn ^= 1
        if self.preferred and (self._turn or not self.regular):
            return self.preferred.pop()
        return self.regular.pop()
