# The operator's answer to one secondary-task question.

Header header
uint32 question_id        # SecondaryTaskQuestion.id
uint8 answer              # SecondaryTaskQuestion.SAME or MIRRORED
float32 response_time     # s from the stimulus appearing to the answer, as the presenter measured it; 0: not measured (the task counts from the question's stamp)
