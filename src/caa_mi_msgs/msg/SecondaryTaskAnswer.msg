# The operator's answer to one secondary-task question.

Header header
uint32 question_id        # SecondaryTaskQuestion.id
uint8 answer              # SecondaryTaskQuestion.SAME or MIRRORED
