"""Appendix A of Putkaradze & Rogers: the hand-derived H_x of the disk (A.1) and the ball (A.2),
transcribed and audited against independent references (``reproduce pr-appendixA``).

The transcription, the table and the comparison are apart:

- :mod:`~rollingrobots.ball.appendix_a.disk`: A.1, (A.5)-(A.25), one function per printed formula;
- :mod:`~rollingrobots.ball.appendix_a.ball`: A.2, (A.30)-(A.71), one function per printed formula;
- :mod:`~rollingrobots.ball.appendix_a.table`: data only -- the audited formulas, each row's
  reference, the derived forms of the formulas found wrong as extracted;
- :mod:`~rollingrobots.ball.appendix_a.audit`: the comparison at random states and its status
  label (:data:`~rollingrobots.ball.appendix_a.audit.STATUS_RTOL`);
- :mod:`~rollingrobots.ball.appendix_a.display`: the chapter's side-by-side display of the
  printed formulas (``data/pr_appendix_a_printed.json``) and the derived ones.
"""
