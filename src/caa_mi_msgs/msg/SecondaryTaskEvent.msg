# What happened in a secondary-task session: start, end, each question and its outcome.

uint8 START=0
uint8 END=1
uint8 QUESTION=2          # a question was presented
uint8 ANSWER=3            # an answer arrived in time: correct and response_time are set
uint8 MISSED=4            # no answer within the question's timeout

# The sessions (session): during a trial, or the baseline (the secondary task alone).
string SESSION_TRIAL=trial
string SESSION_BASELINE=baseline

Header header
uint8 type
string session            # SESSION_TRIAL or SESSION_BASELINE
uint32 question_id        # 0 for START and END
string stimulus_id
uint8 answer              # ANSWER: what the operator answered (SecondaryTaskQuestion.SAME/MIRRORED)
bool correct              # ANSWER: the answer was right
float32 response_time     # ANSWER: s from presentation to answer
uint32 answers            # answers so far in this session
uint32 correct_answers    # correct answers so far in this session
uint32 missed             # questions missed so far in this session
