; problem of _blocks.pddl
; expect error at "blok": undefined type 'blok'
(define (problem p1)
  (:domain bw)
  (:objects a b c - blok)
  (:init (clear a) (clear b) (ontable a) (on b c) (handempty)
         (= (total-cost) 0) (= (weight a) 1) (= (weight b) 2) (= (weight c) 3))
  (:goal (and (on a b) (not (clear c))))
  (:metric minimize (total-cost)))
