; problem of _blocks.pddl
; expect error at "on b c a": wrong number of arguments for predicate 'on': expected 2
(define (problem p1)
  (:domain bw)
  (:objects a b c - block)
  (:init (clear a) (clear b) (ontable a) (on b c a) (handempty)
         (= (total-cost) 0) (= (weight a) 1) (= (weight b) 2) (= (weight c) 3))
  (:goal (and (on a b) (not (clear c))))
  (:metric minimize (total-cost)))
