"""Drop one chapter's cached execution so the next book build re-executes it (``make chapter``).

Usage: ``python tools/uncache_chapter.py book/_build/.jupyter_cache book/chapters/NAME.md``
"""

import sys
from pathlib import Path


def main(cache_dir: str, chapter: str) -> int:
    path = Path(chapter).resolve()
    if not path.is_file():
        print(f"no such chapter: {chapter} (chapters are book/chapters/*.md)", file=sys.stderr)
        return 2
    if not Path(cache_dir).is_dir():
        return 0  # nothing cached yet: the build executes everything
    from jupyter_cache import get_cache

    cache = get_cache(cache_dir)
    # A record is the chapter's when its path ends in the same book-relative path (chapters/NAME.md):
    # a cache copied from another checkout (a seeded build) records that checkout's absolute paths.
    def same_chapter(uri: str) -> bool:
        return Path(uri).resolve() == path or Path(uri).parts[-2:] == path.parts[-2:]

    dropped = [r.pk for r in cache.list_cache_records() if same_chapter(r.uri)]
    for pk in dropped:
        cache.remove_cache(pk)
    print(f"{chapter}: {len(dropped)} cached execution(s) dropped; it will be re-executed")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(*sys.argv[1:]))
