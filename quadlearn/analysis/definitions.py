"""What decides the studies' verdicts beside their rules' comparisons, fixed with the rules before the runs they
judge (issue 44) and part of the rules' digest that a store records when its runs begin: how a trial scores, what
keeps it a crawl, what a fall is, how the hardware proxy scores, how each measure a claim reads is made, and each
study's optimum (the policy its claims read). These are the definitions of the crawl with margin (`config.MARGIN`);
a study's rules under that profile (`Study.under`) carry them.
"""

from __future__ import annotations

from quadlearn.analysis.epsilon_probes import THRESHOLD
from quadlearn.analysis.proxy import PROXY, SPEED_KEPT
from quadlearn.experiments.config import MARGIN
from quadlearn.reporting.decisions import Definition
from quadlearn.simulation.robot import FALL_HEIGHT, FALL_UPRIGHT, LEG_LENGTH
from quadlearn.simulation.trial import AIR_GAP, STEP_SHARE, SimulatorConfig

FALL_REGIME_SHARE = 0.05  # the share of perturbation trials that must fall for a condition to be a fall regime

SCORE = Definition(
    "score", "a trial scores the distance its torso makes along its initial heading in the scored part, over the "
             "scored duration [mm/s] (thesis section 4.3), and in leg lengths per second over LEG_LENGTH (the "
             "model's hip to toe); a trial that falls or leaves the crawl keeps the distance it made to there",
    (("simulator.duration", SimulatorConfig().duration), ("LEG_LENGTH", LEG_LENGTH)))
CRAWL = Definition(
    "crawl", "a trial leaves the crawl, and stops counting, once two or more toes have been AIR_GAP above the ground "
             "under them for crawl_limit of the last crawl_window gait cycles (windows after the walk's first "
             "cycle, shortened to what the trial holds after it), or at the end of the drag_limit-th successive "
             "swing of one foot that rose less than STEP_SHARE of the plan's lift; every study keeps it, the "
             "hardware proxy too (its trials are scored as the simulation's are), a trot excepted (no crawl: its "
             "trials run whole)",
    (("AIR_GAP", AIR_GAP), ("STEP_SHARE", STEP_SHARE),
     *((name, MARGIN[name]) for name in ("simulator.crawl_limit", "simulator.crawl_window", "simulator.drag_limit"))))
FALL = Definition(
    "fall", "a trial falls where its torso is lower than FALL_HEIGHT or its up axis's world z is under FALL_UPRIGHT "
            "(robot.has_fallen), or the integrator diverged, anywhere in its scored part: a crawl trial the crawl "
            "rule cut short falls if it falls later (its exposure is the whole trial, as a trot's), and one that "
            "does not is no fall; every count of falls (a search's perturbations, fresh trials, the fall regime) "
            "counts falls only, never trials cut short",
    (("FALL_HEIGHT", FALL_HEIGHT), ("FALL_UPRIGHT", FALL_UPRIGHT)))
HELD_OPTIMUM = Definition(
    "optimum", "a run's optimum is its best held policy: the first iteration at its highest held score (the "
               "thesis's), re-scored on fresh nondeterministic trials whose seeds every run of the store shares")
CHAPTER5_OPTIMUM = Definition(
    "chapter 5's optimum", "the policy Table 5.3, the robot budget and the animation start from: among the Hill "
                           "Climbing 1 runs' optima on either model, the one with the highest re-scored mean (its "
                           "fresh trials, not its held score, which favours a lucky trial)")
LEARNER_OPTIMA = Definition(
    "reported policy", "each learner reports the policy its method prescribes for a noisy objective: CMA-ES its "
                       "distribution's mean after its last generation (replayed from its trace), the Gaussian process "
                       "the evaluated policy of highest posterior mean, TPE, hill climbing and policy gradient their "
                       "best held policy (as a run's optimum); each re-scored on fresh trials whose seeds every run "
                       "of a grid seed shares")
BUDGET_PICK = Definition(
    "pick", "a run's pick at a budget of N trials is the policy its learner reports (`reported policy`) from what "
            "it did within its first N trials: CMA-ES its distribution's mean after the last generation within "
            "them, the Gaussian process the policy of highest posterior mean among those evaluated within them, the "
            "others the policy of highest held score within them; re-scored on fresh proxy trials whose seeds the "
            "picks of one grid seed share")
PROXY_TRANSFER = Definition(
    "hardware proxy", "the proxy is the simulation with PROXY's physics and noise (fixed before any result on it), "
                      "scored as the simulation is; an optimum transfers with its cycle rate cut as the thesis cut "
                      "its leg speed, keeping SPEED_KEPT of its increase over the start, stopped short where the cut "
                      "would ask a foot beyond the legs' reach",
    (*sorted((name, value if not isinstance(value, list) else tuple(value)) for name, value in PROXY.items()
             if name != "simulator.crawl_limit"), ("SPEED_KEPT", SPEED_KEPT)))
CHAPTER5_MEASURES = Definition(
    "measures", "a run's re-scored curve samples its held policy every 10 iterations, 4 fresh trials each, common "
                "to the runs; 'curve mean' is its mean over the samples, 'late gain' its last sample less the one "
                "at iteration 120, 'last score' and 'score at 120' those samples; 'distance' a run's optimum from "
                "the mean of Hill Climbing 1's other optima, 'closest approach' the nearest a Policy Gradient 1 "
                "run's held policies come to the mean of Hill Climbing 1's, both in epsilons; 'tilt' the angle "
                "between policy gradient's step and the step without its fallen perturbations")
FALL_CLAIMS = Definition(
    "fall claims", "a claim that reads falls, or where perturbations fall, is decided only where the runs or trials "
                   "its groups read fell at least FALL_REGIME_SHARE of the time in one group at least (falls only, "
                   "counted as `fall` says); else it is 'not measurable here', with the falls it counted; the fall "
                   "regime's probe walks perturbations of the regime's own start (the narrow one) on its ground",
    (("FALL_REGIME_SHARE", FALL_REGIME_SHARE),))
RECOMMENDATION = Definition(
    "recommendation", "per budget, the learner and start of highest mean re-scored pick on the proxy; those as good "
                      "are the ones whose paired difference from it (same seeds, same fresh trials) has a 95% "
                      "interval that reaches 0")
FALL_REGIME = Definition(
    "fall regime", "a condition is a fall regime where at least FALL_REGIME_SHARE of the perturbations a search draws "
                   "around its start fall (falls only, not trials cut short)", (("FALL_REGIME_SHARE", FALL_REGIME_SHARE),))

EPSILONS = Definition(
    "epsilons", "Table 4.1's measured epsilon of a parameter is the smallest step on its ladder whose mean score "
                "change, up and down, is at least THRESHOLD single-trial sds of the start, on fresh trials "
                "scored as the searches score them (the crawl rule kept); the same probes run whole on the same "
                "seeds say whether the rule changes them", (("THRESHOLD", THRESHOLD),))

SIMULATION = (SCORE, CRAWL, FALL)  # what every study's verdicts rest on
