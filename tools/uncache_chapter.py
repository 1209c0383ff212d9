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
    dropped = [r.pk for r in cache.list_cache_records() if Path(r.uri).resolve() == path]
    for pk in dropped:
        cache.remove_cache(pk)
    print(f"{chapter}: {len(dropped)} cached execution(s) dropped; it will be re-executed")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(*sys.argv[1:]))
