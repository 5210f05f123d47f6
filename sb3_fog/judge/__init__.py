"""Human-judge kit: which of two models' skills looks more like an intention? (paper: Humanoid, Puppet)

The paper asks people to compare random pairs of skill videos of FoG and METRA ("which video is
more twisted?"). This package exports such a study and reads it back, blind:

1. :func:`export_questionnaire`: ``n_pairs`` random skills of each model, one GIF each under a
   random name, paired at random with a random left/right order; ``pairs.json`` keeps which model
   is which, outside ``public/`` (the page and its media, which a static server can serve blind too:
   one size, one timestamp, no listings, written in a random order; :mod:`sb3_fog.judge.study`);
2. :func:`serve_questionnaire`: serves the page and its media only; each click is POSTed to
   ``/answer``, checked and appended to ``answers.jsonl`` (:mod:`sb3_fog.judge.server`; the page
   also keeps the answers and offers them as a download, for when it is opened without the server);
3. :func:`tally`: the share of choices for each model, skipping (and counting) invalid lines.

Command line: ``sb3-fog judge export|serve|tally ...``.
"""

from sb3_fog.judge.answers import AnswerError, AnswerLog, tally, validate_answer
from sb3_fog.judge.export import Questionnaire, export_questionnaire
from sb3_fog.judge.server import StudyServer, serve_questionnaire

__all__ = [
    "AnswerError",
    "AnswerLog",
    "Questionnaire",
    "StudyServer",
    "export_questionnaire",
    "serve_questionnaire",
    "tally",
    "validate_answer",
]
