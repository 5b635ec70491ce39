; Three blocks: c on a, b on the table; build the tower a on b on c.
(define (problem stack-3)
  (:domain blocksworld)
  (:objects a b c - block)
  (:init (clear c) (on c a) (ontable a) (clear b) (ontable b) (handempty))
  (:goal (and (on a b) (on b c))))
