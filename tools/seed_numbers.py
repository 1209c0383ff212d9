"""Write data/ledger/seed_numbers.json: what each paper's extracted text numbers (issue 10 item 5).

    .venv/bin/python tools/seed_numbers.py [SEEDS_DIR]      # default: ../shared/seeds

The ledger's required items (``rollingrobots.ledger.required_items``) were read from the seed texts by
hand.  This file stores, per paper, the seed file's name and SHA-256 and the equation numbers and named
items :func:`rollingrobots.ledger.numbers_in_seed_text` reads from it, so that ``make test`` checks the
rows against the papers' own numbering on a machine without the seed texts (CI); where the texts are
present, tests/test_ledger.py also checks that this file is what they give.
"""

import hashlib
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "lib"))

from rollingrobots import ledger  # noqa: E402


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    seeds = Path(args[0]) if args else ROOT.parent / "shared" / "seeds"
    out = {}
    for paper in ledger.PAPERS:
        f = seeds / ledger.SEED_FILES[paper]
        if not f.is_file():
            print(f"error: {f} not found (give the seed texts' folder: python tools/seed_numbers.py DIR)",
                  file=sys.stderr)
            return 2
        data = f.read_bytes()
        out[paper] = {"seed": f.name, "sha256": hashlib.sha256(data).hexdigest(),
                      **ledger.numbers_in_seed_text(paper, data.decode())}
    path = ROOT / "data" / "ledger" / "seed_numbers.json"
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {path.relative_to(ROOT)}: " + ", ".join(f"{p} {len(v['equations'])} equations, "
                                                         f"{len(v['named'])} named" for p, v in out.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
