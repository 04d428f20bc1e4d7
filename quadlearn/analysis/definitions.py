"""What decides the studies' verdicts beside their rules' comparisons, fixed with the rules before the runs they
judge (issue 44) and part of the rules' digest that a store records when its runs begin: how a trial scores, what
keeps it a crawl, what a fall is, how the hardware proxy scores, and each study's optimum (the policy its claims
read). These are the definitions of the crawl with margin (`config.MARGIN`); a study's rules under that profile
(`Study.under`) carry them.
"""

from __future__ import annotations

from quadlearn.experiments.config import MARGIN
from quadlearn.reporting.decisions import Definition
from quadlearn.simulation.robot import FALL_HEIGHT, FALL_UPRIGHT
from quadlearn.simulation.trial import AIR_GAP, STEP_SHARE

SCORE = Definition(
    "score", "a trial scores the distance its torso makes along its initial heading in the scored part, over the "
             "scored duration [mm/s] (thesis section 4.3); a trial that falls or leaves the crawl keeps the distance "
             "it made to there", ("simulator.duration", 10.0))
CRAWL = Definition(
    "crawl", "a trial leaves the crawl, and stops counting, once two or more toes have been AIR_GAP above the ground "
             "under them for crawl_limit of the last crawl_window gait cycles (whole windows after the walk's first "
             "cycle), or at the end of the drag_limit-th successive swing of one foot that rose less than STEP_SHARE "
             "of the plan's lift; every study keeps it, the hardware proxy too (its trials are scored as the "
             "simulation's are), a trot excepted (no crawl: its trials run whole)",
    (("AIR_GAP", AIR_GAP), ("STEP_SHARE", STEP_SHARE),
     *((name, MARGIN[name]) for name in ("simulator.crawl_limit", "simulator.crawl_window", "simulator.drag_limit"))))
FALL = Definition(
    "fall", "a trial falls where its torso is lower than FALL_HEIGHT or its up axis's world z is under FALL_UPRIGHT "
            "(robot.has_fallen), or the integrator diverged; a trial the crawl rule cut short did not fall, and "
            "every count of falls (a search's perturbations, fresh trials, the fall regime) counts falls only",
    (("FALL_HEIGHT", FALL_HEIGHT), ("FALL_UPRIGHT", FALL_UPRIGHT)))
HELD_OPTIMUM = Definition(
    "optimum", "a run's optimum is its best held policy: the first iteration at its highest held score (the "
               "thesis's), re-scored on fresh nondeterministic trials whose seeds every run shares; a study's best "
               "policy (chapter 5's optimum: Table 5.3's, the robot budget's and the animation's start) is the Hill "
               "Climbing 1 optimum with the highest held score")
LEARNER_OPTIMA = Definition(
    "reported policy", "each learner reports the policy its method prescribes for a noisy objective: CMA-ES its "
                       "distribution's mean after its last generation (replayed from its trace), the Gaussian process "
                       "the evaluated policy of highest posterior mean, TPE, hill climbing and policy gradient their "
                       "best held policy (as chapter 5's optimum); each re-scored on fresh trials whose seeds every "
                       "run shares")
BUDGET_PICK = Definition(
    "pick", "a run's pick at a budget of N trials is the policy of highest held score among those it held within "
            "its first N trials (a robot owner knows those scores without further trials), re-scored on fresh proxy "
            "trials whose seeds every pick shares")
FALL_REGIME = Definition(
    "fall regime", "a condition is a fall regime where at least FALL_REGIME_SHARE of the perturbations a search draws "
                   "around its start fall (falls only, not trials cut short)", (("FALL_REGIME_SHARE", 0.05),))

SIMULATION = (SCORE, CRAWL, FALL)  # what every study's verdicts rest on
